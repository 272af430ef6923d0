"""vehicle (under construction in this session)."""
