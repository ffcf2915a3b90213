"""Where the handler's time goes, line by line, on the benchmark's sample kimono.

The work, and the options (``--help``), are in ``kimono_lab/profile_handler.py``.
"""
from kimono_lab import profile_handler

if __name__ == "__main__":
    profile_handler.main()
