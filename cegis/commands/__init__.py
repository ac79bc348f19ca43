"""One module per `cegis` subcommand: `add_arguments(parser)` and `run(args) -> int`."""
