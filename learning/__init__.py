"""rpinn.learning: torch backend (never imports sympy)."""
