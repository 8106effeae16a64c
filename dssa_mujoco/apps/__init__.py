"""The commands: what ``dssa`` does with a scenario and where it writes.

``cli`` parses the command line; ``runner`` (``dssa run``), ``compare``,
``dyno_run``, ``sweep`` and ``render`` (the video, also run as a child
process) carry out the commands; ``outputs`` reads and writes the output
folders.
"""
