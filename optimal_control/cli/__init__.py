"""The optimal-control commands of the ``mavpin`` command line: ``plan`` and ``reproduce``.

Each module has the command interface of :mod:`mavpin.cli` (``NAME``, ``HELP``,
``add_arguments(parser)``, ``run(args) -> int``) and is registered like the core commands, as
an entry point of the group ``mavpin.commands`` in ``pyproject.toml``; ``mavpin`` never imports
this package.
"""
