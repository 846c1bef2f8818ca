"""Readers and writers. They only parse and serialise; algorithms live elsewhere."""
