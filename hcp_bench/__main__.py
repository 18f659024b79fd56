import sys

from hcp_bench.cli import main

sys.exit(main())
