"""Watching trials: self-contained HTML replays, MP4/GIF videos and a live window.

Modules: ``frames`` (recording -> per-frame drawable data and drawing geometry, shared by
all three), ``html`` + ``replay.html`` (the replay page), ``mplview`` (the matplotlib
picture), ``gif`` (a compact GIF writer), ``animate`` (videos), ``live`` (the window),
``cli`` (the ``replay``, ``animate`` and ``watch`` commands). Nothing heavy is imported
here, so the CLI can register the commands cheaply.
"""
