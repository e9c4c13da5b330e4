"""The ``grasper`` command: the composition root that wires every layer together.

``cli`` is the only package allowed to import ``server``; nothing imports ``cli``.
Each subcommand lives in its own module and imports its heavy dependencies (torch,
PyBullet, FastAPI) inside the command, so that ``grasper --help`` stays fast.
"""

from __future__ import annotations

import typer

from cli import calibrate, controllers, devices, experiment
from cli.serve import serve
from cli.sim import sim
from cli.train import train

app = typer.Typer(
    name="grasper",
    help="Control and supervision of the SNS-driven soft pneumatic grasper.",
    no_args_is_help=True,
    add_completion=False,
)
app.command()(serve)
app.command()(sim)
app.command()(train)
devices.register(app)
app.add_typer(calibrate.app, name="calibrate")
app.add_typer(experiment.app, name="experiment")
controllers.register(app)
