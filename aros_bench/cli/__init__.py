"""The command line: click only, thin commands that call the harness and the report."""
