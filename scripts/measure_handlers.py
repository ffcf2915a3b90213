"""How much a frame costs with each way of driving the keys, and whether it is on time.

    python scripts/measure_handlers.py [--density 4] [--frames 96] [--repeats 3]

The work is ``kimono_lab.measure_handlers``; ``--help`` lists the options.
"""
from kimono_lab import measure_handlers

if __name__ == "__main__":
    measure_handlers.main()
