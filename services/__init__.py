"""One process per service; each folder holds one, started with ``python -m services.<name>``."""
