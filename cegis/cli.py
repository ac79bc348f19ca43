"""The `cegis` command: `main(argv) -> int`, one module per subcommand in cegis/commands/.

Each command module defines `add_arguments(parser)` and `run(args) -> int`. Modules are imported
only when their subcommand runs, so `cegis lint` never pays for torch or pybullet.
Exit codes: 0 success, 1 findings or violations (as each command says), 2 bad input, 3 no
verdict (a run that could not decide: every simulation of a campaign failed, an episode ended
in an error); 141 when the reader of the output went away (`| head`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from cegis.diagnostics import CegisError

NO_VERDICT = 3  # the exit status of a run that reached no verdict
BROKEN_PIPE = 141  # a shell's status for a process its reader's exit stopped (128 + SIGPIPE)

# subcommand -> (module in cegis.commands, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("check", "run Algorithm 1: synthesize, falsify, learn the perception model, repeat"),
    "lint": ("lint", "check .scn and .mtl files and print diagnostics"),
    "monitor": ("monitor", "robustness of the specs of an .mtl file on a CSV trace"),
    "simulate": ("simulate", "run one closed-loop episode of a scenario on the simulator"),
    "identify": ("identify", "measure how well the surrogate dynamics match the simulator"),
    "train-perception": ("train_perception", "train a perception network on rendered frames"),
    "falsify": ("falsify", "search the parameter space for counterexamples of a controller"),
    "certify": ("certify", "bound a controller's violation probability on i.i.d. simulated worlds"),
    "report": ("report", "render the HTML report of a check run again from its folder"),
    "model": ("model", "learn the perception error model from falsification runs; show, plot it"),
    "synth": ("synth", "synthesize controller parameters robust to the perception error model"),
    "prove": ("prove", "prove phi_M on the surrogate by interval reachability over boxes of X_M^0"),
    "lsp": ("lsp", "run the language server for .scn and .mtl files over stdio"),
}


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line and exit 2 (no usage dump)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise CegisError(f"{self.prog}: {message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="cegis",
        description="Counterexample-guided synthesis of perception models and control.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_text) in COMMANDS.items():
        command = sub.add_parser(name, help=help_text, description=help_text)
        command.set_defaults(_module=module)
        _command_module(module).add_arguments(command)
    return parser


def _command_module(module: str):
    return importlib.import_module(f"cegis.commands.{module}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            build_parser().print_help()
            return 2
        code = int(_command_module(args._module).run(args))
        sys.stdout.flush()  # a closed pipe shows here, where it is handled, not at exit
        return code
    except CegisError as error:
        for line in error.lines():
            print(line, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cegis: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`cegis model show ... | head`): stop quietly, as Unix tools do;
        # stdout goes to /dev/null so that the interpreter's final flush raises nothing more.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return BROKEN_PIPE
    except OSError as error:  # a file the checks of cegis.files could not foresee (disk full)
        where = f"{error.filename}: " if error.filename else ""
        print(f"cegis: {where}{error.strerror or error}", file=sys.stderr)
        return 2
