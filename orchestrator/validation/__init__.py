"""Validation against wind-tunnel data: flux laws, the sweep reader, the fit, the figures."""
