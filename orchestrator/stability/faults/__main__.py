import sys

from ..suite import main

sys.exit(main(["--faults", *sys.argv[1:]]))
