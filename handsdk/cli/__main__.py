import sys

from handsdk.cli import main

sys.exit(main())
