"""``python -m enginemount.cli`` runs the command-line interface."""

from enginemount.cli import main

main()
