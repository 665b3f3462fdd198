"""Sub-commands of ``weed``; each module has ``register(subparsers)``."""
