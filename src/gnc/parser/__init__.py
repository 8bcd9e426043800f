"""Front ends: ``.gn`` goal networks and HyTech ``.hy`` models, text to IR with spans."""
