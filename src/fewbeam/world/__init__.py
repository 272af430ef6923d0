"""world (under construction in this session)."""
