"""Subcommands of the ``frictionwrench`` command line, one module each.

Each module defines ``add_parser(subparsers)`` that registers its subcommand with
``func=run``, where ``run(args)`` returns a JSON-ready object (``--json``) or a string.
"""
