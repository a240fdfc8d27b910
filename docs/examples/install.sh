pip install torch==2.13.0 && pip install -e ".[rl,plot]" && puma-eval     # the main job: the baseline evaluation
pip install torch==2.13.0 && pip install -e ".[dev]" && pytest            # the tests
