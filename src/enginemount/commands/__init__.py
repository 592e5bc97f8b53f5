"""CLI commands kept in modules of their own, registered on :data:`enginemount.cli.main`.

Each module imports ``main`` and the shared helpers from :mod:`enginemount.cli` and declares its
command with ``@main.command(...)``; :mod:`enginemount.cli` imports them at its end.
"""
