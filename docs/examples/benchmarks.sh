python -m benchmarks                    # every section, into benchmarks/results.json
python -m benchmarks --quick            # small sizes, about a minute: a smoke run
python -m benchmarks --only eval        # puma-eval's three runs, into benchmarks/results-eval.json
python -m benchmarks.nominal_model      # the controllers' model against MuJoCo, per batch size
