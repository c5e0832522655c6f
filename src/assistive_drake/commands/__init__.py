"""Extra ``assistive-drake`` subcommands: each module defines ``register(subparsers)``."""
