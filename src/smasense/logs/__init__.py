"""Raw rig logs: the on-disk format (schema), writers and (later) readers and validation."""
