"""One module per ``sedtrack`` subcommand; each exposes ``register(subparsers)``."""
