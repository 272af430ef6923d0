"""simulate (under construction in this session)."""
