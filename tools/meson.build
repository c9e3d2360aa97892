# tools/: command-line programs built on lib/ (and, for some, on the daemon's pipeline).
