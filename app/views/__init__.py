"""What the user looks at: the route, the composite and its photos."""
