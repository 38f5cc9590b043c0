import sys

try:
    from analysis.cli import main
except KeyboardInterrupt:  # Ctrl-C during the first imports: one line, not a traceback
    print("crawlergrip: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
