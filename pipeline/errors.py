class InputError(ValueError):
    """Bad input: the message names the file, topic, row or field."""
