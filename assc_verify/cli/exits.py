"""The command line's exit codes (see :mod:`assc_verify.cli`)."""

EXIT_OK, EXIT_FINDING, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERNAL, EXIT_OUTPUT, EXIT_INTERRUPTED, EXIT_PIPE, EXIT_TERMINATED = 70, 74, 130, 141, 143
