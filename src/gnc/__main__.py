# ``python -m gnc``: the entry module comes first (it installs the SIGINT handler).
from gnc.entry import console

console()
