import sys

from cegis.cli import main

sys.exit(main())
