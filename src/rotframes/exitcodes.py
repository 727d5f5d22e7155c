"""The exit codes of the ``rotframes`` command: one set for every subcommand."""

#: success: every file read and passed
EXIT_OK = 0
#: a check failed, or two logs differ
EXIT_FAIL = 1
#: bad input: a usage error, an unreadable file, an impossible parameter (one line on stderr)
EXIT_USAGE = 2
#: nothing to check: every file read, none failed, and one holds nothing its checks could
#: judge (a trajectory with no measured stream: a TUM file, a PoseStamped-only bag)
EXIT_NOTHING = 3
#: interrupted (Ctrl-C): 128 + SIGINT
EXIT_INTERRUPTED = 130
