"""``python -m minjerk_cli`` runs the command-line tool."""

from minjerk_cli._launch import main

__all__: list[str] = []

if __name__ == "__main__":
    main()
