"""One module per command: each resolves its inputs, calls the library and hands the result to one formatter
of :mod:`assc_verify.cli.format`; ``run(args) -> exit code``."""
