"""The ``enginemount fit-mount`` command (to be written)."""
