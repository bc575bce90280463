"""`python -m hfuzzy_nav.cli`: the same as `hfuzzy-nav`."""
import sys

from hfuzzy_nav.cli import main

if __name__ == '__main__':
    sys.exit(main())
