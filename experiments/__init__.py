"""The top layer: looking at plans (figures, GIS export) and reproducible experiments."""
