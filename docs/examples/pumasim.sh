python -m benchmarks.pumasim replay                          # the log's step on both plants, RMS joint error
python -m benchmarks.pumasim geometry                        # the log's tip against both geometries
python -m benchmarks.pumasim figure docs/pumasim_replay.png  # the replay figure
puma-eval --scenarios pumasim                                # every controller on C4 on the course simulator
