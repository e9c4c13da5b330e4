"""The ``grasper`` command: the composition root that wires every layer together.

``cli`` is the only package allowed to import ``server``; nothing imports ``cli``.
Each subcommand lives in its own module and imports its heavy dependencies lazily so
that ``grasper --help`` stays fast.
"""

from __future__ import annotations

import typer

app = typer.Typer(
    name="grasper",
    help="Control and supervision of the SNS-driven soft pneumatic grasper.",
    no_args_is_help=True,
    add_completion=False,
)
