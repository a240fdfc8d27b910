"""The course simulator ("pumasim") against this project's plants: its logged step experiment,
replays of it, fits to it. ``python -m benchmarks.pumasim --help`` lists the commands; README.md
here says what each one measured."""
