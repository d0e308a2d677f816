"""Side panels: categories, problems."""
