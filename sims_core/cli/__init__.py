"""The `sims` command (SPEC §4): `main` parses and dispatches; each subcommand imports what it uses."""
