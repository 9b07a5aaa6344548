"""The ``rotorbase`` command line.

Thin commands: each part of rotorbase owns its commands (``rotorbase.catalog.cli``,
``rotorbase.sizing.cli``, ...), imported only when used so that ``rotorbase --help``
stays fast and a broken part never hides the others. Data goes to stdout, messages to
stderr. Exit codes: 0 success, 1 a user error (one paragraph saying what and how to
fix it), 2 bad usage.
"""

from __future__ import annotations

import importlib
import sys
import warnings

import click

from rotorbase import __version__
from rotorbase.errors import RotorbaseError, RotorbaseWarning

# command name -> "module:attribute"
COMMANDS = {
    "catalog": "rotorbase.catalog.cli:catalog",
    "plugins": "rotorbase.catalog.cli:plugins_command",
    "regress": "rotorbase.regressions.cli:regress",
    "size": "rotorbase.sizing.cli:size",
    "sensitivity": "rotorbase.sizing.cli:sensitivity",
    "rotor": "rotorbase.sizing.cli:rotor",
    "recommend": "rotorbase.sizing.recommend.cli:recommend",
    "sweep": "rotorbase.sizing.sweep_cli:sweep",
}


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, RotorbaseWarning):
        click.echo(f"Warning: {message}", err=True)
    else:
        click.echo(warnings.formatwarning(message, category, filename, lineno, line), err=True, nl=False)


class RotorbaseGroup(click.Group):
    """A lazily loading group that turns rotorbase errors into one-paragraph exits."""

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(COMMANDS))

    def get_command(self, ctx, name):
        cmd = super().get_command(ctx, name)
        if cmd is not None or name not in COMMANDS:
            return cmd
        module, attr = COMMANDS[name].split(":")
        try:
            return getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            # A part that cannot load must not hide the others.
            @click.command(name, help=f"(unavailable: {exc})")
            def unavailable():
                raise click.ClickException(f"the '{name}' command cannot load: {exc}")

            return unavailable

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except RotorbaseError as exc:
            raise click.ClickException(str(exc)) from None


@click.group(cls=RotorbaseGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="rotorbase")
def cli():
    """rotorbase: propulsion parts, component laws, sizing and build recommendation for
    electric multicopters.

    \b
    Main job:   rotorbase recommend examples/agri-quad.toml
    Sizing:     rotorbase size examples/mg1.toml
    Catalog:    rotorbase catalog list motor --kv 100:200
    """
    warnings.showwarning = _show_warning


def main(argv=None):
    """Console-script entry point."""
    return cli.main(args=argv, prog_name="rotorbase")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
