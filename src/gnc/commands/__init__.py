"""One module per ``gnc`` subcommand; each exposes ``run(args) -> int``."""
