"""Passes from the goal-network IR towards the targets (elaboration, scheduling, groups, automata)."""
