"""Where the handler's time goes, line by line, on the benchmark's sample kimono.

    python scripts/profile_handler.py [--frames 48] [--repeats 4] [--out bench/handler_profile.txt]

The work is ``kimono_lab.profile_handler``; ``--help`` lists the options.
"""
from kimono_lab import profile_handler

if __name__ == "__main__":
    profile_handler.main()
