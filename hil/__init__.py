"""Board-in-the-loop bridges: simavr harness, serial and CAN links to real boards.

Boards only: the co-simulation that puts a board in a loop is handed in by the caller
(``wnc hil``), never imported from here (docs/architecture.md).
"""
