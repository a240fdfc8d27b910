puma-eval --controllers osc osc_observer docs/examples/my_controller.py:ComputedTorquePD
puma-eval --controllers osc docs/examples/osc_wrapper.py:MyController --scenarios nominal
