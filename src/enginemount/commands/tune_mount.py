"""The ``enginemount tune-mount`` command (to be written)."""
