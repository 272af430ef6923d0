"""measurement (under construction in this session)."""
