"""Layer 6, pages: generators of the response report and of docs/validation*.md; nothing below imports them.

See docs/architecture.md."""
