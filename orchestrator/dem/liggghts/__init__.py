"""LIGGGHTS as the DEM: the deck, the standalone runner, and the coupled worker and its peer."""
