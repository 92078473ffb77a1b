"""Hand-made policies (baselines, planners, the horizon search), their registry by name
(`registry.POLICIES`, `evaluate.py policy=<name>`), the analytic bound, and the evaluation
harness every policy, learned or not, is scored by. Imports the env layer and the base only.
"""
