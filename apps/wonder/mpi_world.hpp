// The processes of one `mpirun` launch (Open MPI's C API), or this process alone (issue 12).
// MPI is an optional component: without it (WONDER_HAVE_MPI undefined) the world is always one
// process. With it, MPI is initialised only when the process was started by a launcher
// (mpirun, srun: it sets OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK), so a plain `wonder run`
// never touches MPI. Only what the sweeps and training need: rank, size, a gather of text to
// rank 0 or to every rank, in rank order, a barrier, and abort (a rank that fails stops the whole
// launch instead of leaving the others waiting in a collective).
#ifndef WONDER_APPS_WONDER_MPI_WORLD_HPP
#define WONDER_APPS_WONDER_MPI_WORLD_HPP

#include <cstddef>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef WONDER_HAVE_MPI
#include <mpi.h>
#endif

namespace wonder_cli {

class MpiWorld {
public:
    //! The world of this process: initialises MPI on first call when launched by mpirun.
    static MpiWorld& get() {
        static MpiWorld world;
        return world;
    }

    MpiWorld(const MpiWorld&) = delete;
    MpiWorld& operator=(const MpiWorld&) = delete;

    [[nodiscard]] int rank() const noexcept { return rank_; }
    [[nodiscard]] int size() const noexcept { return size_; }
    //! True when more than one process takes part.
    [[nodiscard]] bool parallel() const noexcept { return size_ > 1; }

    //! Every rank's text at rank 0, in rank order; the other ranks get nothing.
    [[nodiscard]] std::vector<std::string> gather(const std::string& mine) const {
        return collect(mine, false);
    }

    //! Every rank's text at every rank, in rank order (alone: {mine}).
    [[nodiscard]] std::vector<std::string> all_gather(const std::string& mine) const {
        return collect(mine, true);
    }

    //! Waits for every rank.
    void barrier() const {
#ifdef WONDER_HAVE_MPI
        if (parallel()) {
            MPI_Barrier(MPI_COMM_WORLD);
        }
#endif
    }

    //! Stops every process of the launch with `code` (MPI_Abort); alone, std::exit.
    [[noreturn]] void abort(int code) const {
#ifdef WONDER_HAVE_MPI
        if (parallel()) {
            MPI_Abort(MPI_COMM_WORLD, code);
        }
#endif
        std::exit(code);
    }

private:
    MpiWorld() {
#ifdef WONDER_HAVE_MPI
        if (launched()) {
            MPI_Init(nullptr, nullptr);
            initialised_ = true;
            MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
            MPI_Comm_size(MPI_COMM_WORLD, &size_);
        }
#endif
    }

    ~MpiWorld() {
#ifdef WONDER_HAVE_MPI
        if (initialised_) {
            MPI_Finalize();
        }
#endif
    }

    //! gather (to rank 0) or all_gather (to everyone): the lengths first, then the texts.
    [[nodiscard]] std::vector<std::string> collect(const std::string& mine, bool everyone) const {
#ifdef WONDER_HAVE_MPI
        if (parallel()) {
            const int length = checked_length(mine.size());
            std::vector<int> lengths(static_cast<std::size_t>(size_), 0);
            if (everyone) {
                MPI_Allgather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, MPI_COMM_WORLD);
            } else {
                MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
            }
            std::vector<int> offsets(static_cast<std::size_t>(size_), 0);
            std::size_t total = 0;
            for (std::size_t r = 0; r < lengths.size(); ++r) {
                offsets[r] = static_cast<int>(total);
                total += static_cast<std::size_t>(lengths[r]);
                (void)checked_length(total);
            }
            const bool receives = everyone || rank_ == 0;
            std::string all(receives ? total : 0, '\0');
            if (everyone) {
                MPI_Allgatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(),
                               offsets.data(), MPI_CHAR, MPI_COMM_WORLD);
            } else {
                MPI_Gatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(),
                            offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
            }
            std::vector<std::string> out;
            if (receives) {
                for (std::size_t r = 0; r < lengths.size(); ++r) {
                    out.push_back(all.substr(static_cast<std::size_t>(offsets[r]),
                                             static_cast<std::size_t>(lengths[r])));
                }
            }
            return out;
        }
#else
        (void)everyone;
#endif
        return {mine};
    }

    //! MPI counts are ints: more than 2 GiB in one collective is refused with a clear error
    //! rather than overflowing (a sweep's records are far smaller).
    static int checked_length(std::size_t bytes) {
        if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
            throw std::length_error("MPI gather of " + std::to_string(bytes) +
                                    " bytes: more than the 2 GiB one collective can carry; use "
                                    "more ranks or --shard");
        }
        return static_cast<int>(bytes);
    }

    [[nodiscard]] static bool launched() noexcept {
        for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"}) {
            if (std::getenv(name) != nullptr) {
                return true;
            }
        }
        return false;
    }

    int rank_ = 0;
    int size_ = 1;
    bool initialised_ = false;
};

}  // namespace wonder_cli

#endif  // WONDER_APPS_WONDER_MPI_WORLD_HPP
