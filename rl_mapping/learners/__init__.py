"""Learned agents: the nets, acting with them, the one on-policy loop (`onpolicy`) with A2C's
and PPO's updates, staggered starts, imitation (DAgger), checkpoints of a run and resume, and
loading a trained agent. Imports the policies and env layers and the base only.
"""
