"""Command-line interface of mlg-shimmy (``mlg-shimmy --help``)."""
