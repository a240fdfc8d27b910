python -m benchmarks                    # every section, into benchmarks/results.json
python -m benchmarks --quick            # a smoke run of about a minute, into benchmarks/results-quick.json
python -m benchmarks --only eval        # puma-eval's three runs, into benchmarks/results-eval.json
python -m benchmarks.nominal_model      # the controllers' model against MuJoCo, per batch size
