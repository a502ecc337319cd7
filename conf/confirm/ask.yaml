# The human's green light: insist on asking on a terminal.
mode: ask
