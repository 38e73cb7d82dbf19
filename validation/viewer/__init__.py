"""The rerun viewer: headless and web, pictures of runs and their checks, helper processes."""
