"""The web viewer measured on the sample kimono; see ``kimono_lab/web_check.py``."""
from kimono_lab import web_check

if __name__ == "__main__":
    raise SystemExit(web_check.main())
