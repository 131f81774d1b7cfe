"""Fluid-particle coupling: drag laws, void fraction, momentum exchange."""
