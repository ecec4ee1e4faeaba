import sys

from modeshaper_report.cli import main

sys.exit(main())
