"""Plots: the only matplotlib importer of reactionboom."""
