# One image for every semaforr service; the compose file picks the command.
FROM python:3.11-slim
WORKDIR /app
COPY pyproject.toml README.md ./
COPY shared ./shared
COPY services ./services
COPY worlds ./worlds
RUN pip install --no-cache-dir .
ENV RERUN_ANALYTICS=0
VOLUME ["/data"]
ENTRYPOINT ["semaforr"]
CMD ["--help"]
