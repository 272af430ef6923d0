"""scenario (under construction in this session)."""
