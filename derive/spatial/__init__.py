"""Spatial serial chains (from URDF): the chain model, its symbolic recursive derivation, its spec."""
