# Your own policy from a file or module (rl_mapping.policies.custom):
# python evaluate.py policy=python policy.target=docs/examples/my_policy.py:Greedy
name: python
target: ???
