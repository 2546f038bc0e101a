"""Pure measure functions on particle frames; they never touch files or processes."""
