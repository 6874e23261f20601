"""Helpers with no knowledge of hands or objects: se(3), atomic files, the allocator."""
