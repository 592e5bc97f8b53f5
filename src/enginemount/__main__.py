"""``python -m enginemount`` runs the command-line interface."""

from enginemount.cli import main

main()
