"""``python -m rocketjax_panel``: points to the table builder.

The panel package holds no rocket geometry of its own (it stays numpy-only and never imports
JAX). Tables of a rocket are built from its rocket file by rocketjax:
``python -m rocketjax.io.tables examples/paper.toml --out rocketjax/data``.
"""

from __future__ import annotations

import sys


def main(argv=None) -> int:
    print(
        "rocketjax_panel has no rocket geometry of its own; build the tables of a rocket file "
        "with: python -m rocketjax.io.tables ROCKET.toml --out DIR",
        file=sys.stderr,
    )
    return 2


if __name__ == "__main__":
    sys.exit(main())
